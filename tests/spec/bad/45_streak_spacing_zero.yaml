# expect: style.streak.spacing: must be a number in [0.25, 100], got 0
mcflow: 1
style: {base: streaks, streak: {spacing: 0}}
nodes:
  source: {op: synthetic}
