# domain=extended_tiger: the fields are the keyword arguments of the extended_tiger domain's constructor (planning/domains/extended_tiger.py),
# with its defaults; override any of them, e.g. domain.discount=0.9 domain.max_steps=20.
defaults:
  - /schema/domain/extended_tiger@_here_
  - _self_
