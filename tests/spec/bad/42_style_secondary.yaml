# expect (explain): 42_style_secondary.yaml:5: style.streak.secondary: must be an integer in [0, 16], got 1000000
mcflow: 1
style:
  base: sketchy
  streak: {secondary: 1000000}
nodes:
  source: {op: synthetic}
