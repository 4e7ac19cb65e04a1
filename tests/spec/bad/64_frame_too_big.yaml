# expect (explain): 64_frame_too_big.yaml:4: node 'plate': one 16384x16384 frame is 268 million pixels
mcflow: 1
nodes:
  plate: {op: solid, params: {width: 16384, height: 16384}}
