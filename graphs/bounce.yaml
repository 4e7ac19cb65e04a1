# Squash and stretch with streak lines on a bouncing object (paper Sec. 4.2, Fig. 7): the feature
# stretches along its arc in flight and squashes against the plane at each collision.
#   mcflow run graphs/bounce.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
# For example, the real ping-pong clip of the shared data, outlined by its frame-12 mask:
#   mcflow run graphs/bounce.yaml --set source.path=../shared/data/pingpong_bounce/frames \
#     --set track.outlines=../shared/data/pingpong_bounce/masks/00012.png --set 'track.names=[ball]' --set track.frame=12
# Restyle (only composite onward reruns): --set style.deform.squash=0.8, or --set style=drag.
# cues.mov is the RGBA cue layer alongside (streaks only, ProRes 4444 with alpha) for compositing elsewhere.
mcflow: 1
description: squash and stretch with streak lines, squashing on impact
style: bounce
nodes:
  source:    {op: read_video, params: {path: clip.mp4}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  depth:     {op: depth, inputs: {track: track}}
  collisions: {op: collisions, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion: {op: occlusion, inputs: {frames: source, track: track, background: background}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth, occlusion: occlusion,
                                collisions: collisions}}
  composite: {op: composite, inputs: {frames: source, layer: render, background: background, track: track, depth: depth,
                                      occlusion: occlusion, collisions: collisions}, params: {mode: cells}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: bounce.mp4}}
  layer:     {op: write_layer, inputs: {layer: render}, params: {path: cues.mov}}
