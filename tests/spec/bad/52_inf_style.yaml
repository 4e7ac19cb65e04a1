# expect (explain): style.streak.width: expected a number (default 6.0), got inf; NaN and infinity are not accepted
mcflow: 1
style: {base: streaks, streak: {width: .inf}}
nodes:
  source: {op: solid}
