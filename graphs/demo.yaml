# The embedded demo: a synthetic textured ball bouncing under gravity, with streak lines.
# Runs with no user file:  mcflow run graphs/demo.yaml   (writes demo.mp4)
#
# The ball is tracked for real (camera compensation, LCAT tracker; the synthetic source
# brings its own frame-0 outline). Until the augmentation pipeline lands (issue 4),
# `render` sweeps its streak discs along the tracked centroid path rather than along
# H-filtered smooth sections.
mcflow: 1
description: synthetic bouncing ball with streak lines
style: streaks
nodes:
  source:    {op: synthetic, params: {scene: bounce, width: 640, height: 360, frames: 90, seed: 1}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}}
  render:    {op: render, inputs: {frames: source, track: track}, params: {opacity: 1.0}}
  composite: {op: composite, inputs: {frames: source, layer: render}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: demo.mp4}}
