# expect (explain): a merge key '<<' needs a mapping
mcflow: 1
nodes:
  source:
    <<: solid
