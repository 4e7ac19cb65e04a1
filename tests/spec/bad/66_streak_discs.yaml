# expect (explain): 66_streak_discs.yaml:3: a streak would lay 68000 discs per px/frame of motion
mcflow: 1
style: {base: sketchy, streak: {duration: 1000, spacing: 0.25, secondary: 16}}
nodes:
  src: {op: synthetic}
  render: {op: render, inputs: {frames: src, select: src, track: src, depth: src}}
