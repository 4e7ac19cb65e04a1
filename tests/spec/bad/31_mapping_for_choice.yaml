# expect (explain): param 'scene' must be 'bounce' | 'pendulum' | 'crossing' | 'twins' | 'grow' | 'exit' | 'parts', got {'kind': 'bounce'}
mcflow: 1
nodes:
  source: {op: synthetic, params: {scene: {kind: bounce}}}
