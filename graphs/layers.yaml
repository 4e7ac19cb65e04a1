# The cue layer on its own, for compositing in After Effects or Nuke:
#   cues.mov   ProRes 4444 with straight alpha (set write_layer codec: qtrle for Animation/RLE)
#   cues/      the same layer as a PNG sequence (00000.png, ...)
#   plate.mp4  the untouched source, to composite the layer over
# As in demo.yaml, the feature is tracked and its streaks follow the H-filtered smooth sections.
mcflow: 1
description: synthetic pendulum; RGBA cue layer as ProRes 4444 and PNG, plus the plate
style: streaks
nodes:
  source:  {op: synthetic, params: {scene: pendulum, frames: 60}}
  camera:  {op: camera, inputs: {frames: source}}
  track:   {op: track, inputs: {frames: source, camera: camera}}
  depth:   {op: depth, inputs: {track: track}}
  trails:  {op: trails, inputs: {track: track}}
  sections: {op: sections, inputs: {trails: trails}}
  select:  {op: select, inputs: {sections: sections}}
  render:  {op: render, inputs: {frames: source, select: select, track: track, depth: depth}, params: {opacity: 0.9}}
  layer:   {op: write_layer, inputs: {layer: render}, params: {path: cues.mov}}
  pngs:    {op: write_layer, inputs: {layer: render}, params: {path: cues}}
  write:   {op: write_video, inputs: {frames: source}, params: {path: plate.mp4}}
