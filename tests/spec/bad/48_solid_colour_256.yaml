# expect (explain): param 'color' must be list[int in [0, 255]], got [0, 0, 256]
mcflow: 1
nodes:
  source: {op: solid, params: {color: [0, 0, 256]}}
