# expect (explain): style.ghost.interval: must be a number in [0.015625, 1000], got 0
mcflow: 1
style: {base: ghosts, ghost: {interval: 0}}
nodes:
  source: {op: synthetic}
