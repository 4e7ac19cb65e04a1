# expect (explain): style.streak.color: each component must be a number in [0, 1], got [2.0, 0.0, 0.0]
mcflow: 1
style:
  streak:
    color: [2, 0, 0]
nodes:
  source: {op: solid}
