# xgdrl_accounting: the transition accounting of a run (the actors' counter
# files against the replay's stats); xgdrl-accounting is the thin main.
xgdrl_add_library(xgdrl_accounting
  SOURCES accounting.cc
  DEPS xgdrl_common xgdrl_proto)

xgdrl_add_binary(xgdrl-accounting SOURCES main.cc DEPS xgdrl_accounting)
