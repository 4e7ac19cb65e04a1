# expect (explain): unsupported graph version '1'; this mcflow reads `mcflow: 1`
mcflow: '1'
nodes:
  source: {op: solid}
