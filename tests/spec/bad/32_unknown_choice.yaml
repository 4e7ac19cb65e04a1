# expect: param 'camera' must be 'static' | 'pan' | 'panzoom', got 'dolly'
mcflow: 1
nodes:
  source: {op: synthetic, params: {camera: dolly}}
