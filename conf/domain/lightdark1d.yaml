# domain=lightdark1d: the fields are the keyword arguments of the lightdark1d domain's constructor (planning/domains/lightdark1d.py),
# with its defaults; override any of them, e.g. domain.discount=0.9 domain.max_steps=20.
defaults:
  - /schema/domain/lightdark1d@_here_
  - _self_
