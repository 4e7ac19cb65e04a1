# expect: ghosting would draw 600 lines per streak (streak.duration 12 / ghost.interval 0.02)
mcflow: 1
style: {base: default, ghost: {interval: 0.02}}
nodes:
  src: {op: synthetic}
  render: {op: render, inputs: {frames: src, select: sel, track: trk, depth: dep}}
  cam: {op: camera, inputs: {frames: src}}
  trk: {op: track, inputs: {frames: src, camera: cam}}
  dep: {op: depth, inputs: {track: trk}}
  trl: {op: trails, inputs: {track: trk}}
  sec: {op: sections, inputs: {trails: trl}}
  sel: {op: select, inputs: {sections: sec}}
