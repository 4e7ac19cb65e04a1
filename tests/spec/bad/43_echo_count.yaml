# expect: style.echo.count: must be an integer in [0, 64], got 100000000
mcflow: 1
style:
  base: echoes
  echo: {count: 1e8}
nodes:
  source: {op: synthetic}
