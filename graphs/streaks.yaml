# Streak lines and ghosting on a real clip (paper Sec. 4.1), from one outline per moving object.
#   mcflow run graphs/streaks.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
# CLIP: a video file or a folder of frames. OUTLINES.json: {"frame": F, "features": {"NAME": [[x, y], ...]}}
# in frame F's pixels, or a mask PNG (0 background, 1..N ids) with --set 'track.names=[ball]' --set track.frame=F.
# For example, the real ping-pong clip of the shared data, outlined by its frame-12 mask:
#   mcflow run graphs/streaks.yaml --set source.path=../shared/data/pingpong_bounce/frames \
#     --set track.outlines=../shared/data/pingpong_bounce/masks/00012.png --set 'track.names=[ball]' --set track.frame=12
# Restyle (only render onward reruns): --set style.streak.width=8, or --set style=blur (any preset in styles/).
# sections.png pictures the trails, smooth sections and chosen sections (like the paper's Fig. 5).
mcflow: 1
description: streak lines and ghosting on a clip from one outline per object
style: ghosts
nodes:
  source:    {op: read_video, params: {path: clip.mp4}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  depth:     {op: depth, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion: {op: occlusion, inputs: {frames: source, track: track, background: background}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth, occlusion: occlusion}}
  composite: {op: composite, inputs: {frames: source, layer: render, background: background, track: track, depth: depth,
                                      occlusion: occlusion}, params: {mode: cells}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: streaks.mp4}}
  diagram:   {op: cue_diagram, inputs: {frames: source, trails: trails, sections: sections, select: select, track: track},
              params: {path: sections.png}}
