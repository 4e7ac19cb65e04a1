# The background plate (paper Sec. 4.4): every frame with its tracked features removed, filled from
# neighbouring frames through the camera compensation (inpainted only where no frame shows it).
#   mcflow run graphs/plate.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
mcflow: 1
description: the background plate of a clip, its tracked features removed
nodes:
  source:     {op: read_video, params: {path: clip.mp4}}
  camera:     {op: camera, inputs: {frames: source}}
  track:      {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  background: {op: background, inputs: {frames: source, track: track}}
  write:      {op: write_video, inputs: {frames: background}, params: {path: plate.mp4}}
