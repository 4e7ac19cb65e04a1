# The background plate (paper Sec. 4.4): every frame with its tracked features removed, filled from
# neighbouring frames through the camera compensation (inpainted only where no frame shows it), and
# the occlusion buffer (Sec. 4.3): what stood in front of the features, outlined or not.
#   mcflow run graphs/plate.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
# occlusion.png: a few frames with their plate and what was in front (blue) / remembered (red), like Fig. 9.
mcflow: 1
description: the background plate of a clip (its tracked features removed) and its occlusion buffer
nodes:
  source:     {op: read_video, params: {path: clip.mp4}}
  camera:     {op: camera, inputs: {frames: source}}
  track:      {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion:  {op: occlusion, inputs: {frames: source, track: track, background: background}}
  write:      {op: write_video, inputs: {frames: background}, params: {path: plate.mp4}}
  montage:    {op: occlusion_montage, inputs: {frames: source, background: background, occlusion: occlusion},
               params: {path: occlusion.png}}
