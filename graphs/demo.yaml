# The embedded demo: a synthetic textured ball bouncing under gravity, with streak lines and
# ghosting lines. Runs with no user file:  mcflow run graphs/demo.yaml   (writes demo.mp4)
#
# The whole augmentation pipeline of the paper (Sec. 3 and 4.1) runs on the rendered frames:
# camera compensation, LCAT tracking (the synthetic source brings its own frame-0 outline),
# correspondence trails over the trailing edge, smooth sections, the H-filter, then per frame the
# streaks and ghosts. No ground truth is used on the way.
#   mcflow run graphs/demo.yaml --set style.streak.width=10 --report r.json   # reruns only render onward
mcflow: 1
description: synthetic bouncing ball with streak lines and ghosting
style: ghosts
nodes:
  source:    {op: synthetic, params: {scene: bounce, width: 640, height: 360, frames: 90, seed: 1}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}}
  depth:     {op: depth, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth}, params: {opacity: 1.0}}
  composite: {op: composite, inputs: {frames: source, layer: render}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: demo.mp4}}
