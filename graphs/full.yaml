# Every cue of the paper together on one clip: streak lines, ghosting lines and echoes (Sec. 4.1),
# squash and stretch with the impact squash at collisions (Sec. 4.2), passing behind what stood in
# front of the feature (Sec. 4.3), composited from cells over the background plate (Sec. 4.4).
#   mcflow run graphs/full.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
# For example, the real ping-pong clip of the shared data, outlined by its frame-12 mask:
#   mcflow run graphs/full.yaml --set source.path=../shared/data/pingpong_bounce/frames \
#     --set track.outlines=../shared/data/pingpong_bounce/masks/00012.png --set 'track.names=[ball]' --set track.frame=12
mcflow: 1
description: every cue together (streaks, ghosting, echoes, squash and stretch) on a clip
style:
  base: bounce
  ghost: {enabled: true, interval: 3, opacity: 0.6}
  echo: {enabled: true, count: 2, interval: 6, opacity: 0.35, decay: 0.5}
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
  write:     {op: write_video, inputs: {frames: composite}, params: {path: full.mp4}}
  layer:     {op: write_layer, inputs: {layer: render}, params: {path: cues.mov}}
