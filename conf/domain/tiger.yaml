# domain=tiger: the fields are the keyword arguments of the tiger domain's constructor (planning/domains/tiger.py),
# with its defaults; override any of them, e.g. domain.discount=0.9 domain.max_steps=20.
defaults:
  - /schema/domain/tiger@_here_
  - _self_
