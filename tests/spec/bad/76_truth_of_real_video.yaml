# expect: 5: node 'truth': input 'source' takes synthetic frames, but node 'clip' (op read_video) gives frames; wire a node that gives synthetic frames
mcflow: 1
nodes:
  clip: {op: read_video, params: {path: clip.mp4}}
  truth: {op: synthetic_truth, inputs: {source: clip}}
