# Style parameters interpolated over time (paper Sec. 5: "interpolating between points in
# this parameter space"): the streaks start thin and white, grow wide and turn orange by
# frame 45 (smoothstep), then snap back to thin at frame 70 (hold); whole-number params
# such as the streak length (frames) step with `ease: hold`.
# As in demo.yaml, the feature is tracked and its streaks follow the H-filtered smooth sections.
mcflow: 1
description: synthetic bounce with keyframed streak width, colour and length
style:
  base: streaks
  streak:
    width:    [{frame: 0, value: 3}, {frame: 45, value: 12, ease: smooth}, {frame: 70, value: 3, ease: hold}]
    color:    [{frame: 0, value: [1.0, 1.0, 1.0]}, {frame: 45, value: [1.0, 0.55, 0.1]}]
    duration: [{frame: 0, value: 8}, {frame: 30, value: 16, ease: hold}, {frame: 60, value: 24, ease: hold}]
nodes:
  source:    {op: synthetic, params: {scene: bounce, frames: 90, seed: 2}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}}
  depth:     {op: depth, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth}}
  composite: {op: composite, inputs: {frames: source, layer: render}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: keyframes.mp4}}
