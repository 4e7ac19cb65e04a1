# expect: ghosting would draw 600 lines per streak (streak.duration 12 / ghost.interval 0.02)
mcflow: 1
style: {base: default, ghost: {interval: 0.02}}
nodes:
  src: {op: synthetic}
  render: {op: render, inputs: {frames: src, select: src, track: src, depth: src}}
