# expect: 17_unknown_style_param.yaml:5: style.streak.widht: unknown parameter 'widht' in section 'streak' (did you mean 'width'?)
mcflow: 1
style:
  base: streaks
  streak: {widht: 3}
nodes:
  source: {op: solid}
