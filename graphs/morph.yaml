# A style that moves from one preset to another over time (paper Sec. 5: "novel effects may be
# produced by interpolating between points in this parameter space"): the bouncing ball of the demo
# starts with streak lines (`streaks`) and by frame 80 trails futurist echoes (`echoes`). Every
# numeric param moves along a smoothstep between frames 10 and 80 (colours per component, whole
# numbers rounded); true/false params and names switch at the midpoint (frame 45), so the echoes
# appear there and keep growing more opaque while the streaks fade.
#   mcflow run graphs/morph.yaml                                        # writes morph.mp4
#   mcflow explain graphs/morph.yaml --set style=echoes                 # which frames a style change dirties
# A list of segments chains presets:  style: [{from: streaks, to: echoes, frames: [0, 40]},
#                                             {to: blur, frames: [60, 90], ease: smooth}]
mcflow: 1
description: synthetic bouncing ball whose streak lines morph into echoes
style: {from: streaks, to: echoes, frames: [10, 80], ease: smooth}
nodes:
  source:    {op: synthetic, params: {scene: bounce, width: 640, height: 360, frames: 90, seed: 1}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}}
  depth:     {op: depth, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth}}
  composite: {op: composite, inputs: {frames: source, layer: render}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: morph.mp4}}
