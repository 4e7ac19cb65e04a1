# expect: param 'noise' must be float in [0, 100], got -inf; NaN and infinity are not accepted
mcflow: 1
nodes:
  source: {op: synthetic, params: {noise: -.inf}}
