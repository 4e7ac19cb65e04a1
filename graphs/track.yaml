# Camera compensation, tracking and depth order (paper Sec. 3) for features outlined in one frame.
#   mcflow run graphs/track.yaml --set source.path=CLIP --set track.outlines=OUTLINES.json
#   mcflow export graphs/track.yaml track --set source.path=CLIP --set track.outlines=OUTLINES.json -o tracks.json
#   mcflow export graphs/track.yaml collisions --set source.path=CLIP --set track.outlines=OUTLINES.json -o c.json
# OUTLINES.json: {"frame": F, "features": {"NAME": [[x, y], ...], ...}} in that frame's pixels (or a mask PNG:
# --set track.outlines=mask.png --set 'track.names=[ball]'). Try it on a synthetic clip:
#   mcflow synth crossing -o clip.mp4 --outlines outlines.json
mcflow: 1
description: camera, tracking, depth order and collisions, with an overlay video, a viewport montage and the depth graph
nodes:
  source:    {op: read_video, params: {path: clip.mp4}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  depth:     {op: depth, inputs: {track: track}, params: {picture: depth.png}}
  collisions: {op: collisions, inputs: {track: track}}
  overlay:   {op: overlay, inputs: {frames: source, track: track, depth: depth}}
  write:     {op: write_video, inputs: {frames: overlay}, params: {path: track_overlay.mp4}}
  viewports: {op: camera_montage, inputs: {frames: source, camera: camera}, params: {path: camera.png}}
