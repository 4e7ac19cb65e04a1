# The embedded demo: a synthetic textured ball bouncing under gravity, with streak lines, squashing
# and stretching as it goes. Runs with no user file:  mcflow run graphs/demo.yaml   (writes demo.mp4)
#
# The whole pipeline of the paper (Sec. 3, 4.1, 4.2, 4.4) runs on the rendered frames: camera
# compensation, LCAT tracking (the synthetic source brings its own frame-0 outline), collisions,
# correspondence trails over the trailing edge, smooth sections, the H-filter, the background
# plate, then per frame the streaks and the frame rebuilt from the plate and the ball's cell,
# stretched along its arc in flight and squashed against the floor at each bounce. No ground truth
# is used on the way. With something in front of the ball, see graphs/streaks.yaml (its occlusion
# node) and `mcflow synth bounce --post`.
#   mcflow run graphs/demo.yaml --set style.streak.width=10 --report r.json   # reruns only render onward
#   mcflow run graphs/demo.yaml --set style.deform.squash=0.9                 # reruns only composite onward
mcflow: 1
description: synthetic bouncing ball with streak lines and squash and stretch
style: bounce
nodes:
  source:    {op: synthetic, params: {scene: bounce, width: 640, height: 360, frames: 90, seed: 1}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}}
  depth:     {op: depth, inputs: {track: track}}
  collisions: {op: collisions, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  background: {op: background, inputs: {frames: source, track: track}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth, collisions: collisions},
              params: {opacity: 1.0}}
  composite: {op: composite, inputs: {frames: source, layer: render, background: background, track: track, depth: depth,
                                      collisions: collisions},
              params: {mode: cells}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: demo.mp4}}
