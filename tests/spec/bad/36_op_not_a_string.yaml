# expect (explain): node 'source': missing `op:`
mcflow: 1
nodes:
  source: {op: [solid]}
