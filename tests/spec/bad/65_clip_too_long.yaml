# expect: node 'source': 100000 frames of 4096x4096 are 1.7e+12 pixels; mcflow processes at most 3e+10
mcflow: 1
nodes:
  source: {op: synthetic, params: {width: 4096, height: 4096, frames: 100000}}
