# xgdrl_monitoring: what every process sends to the explainer: resource
# reports (the cluster's resource ledger) and, from actors, their latest
# state; plus the explainer protocol codec (proto/explain.proto). Senders
# never block the caller (bounded queues, drops counted).
xgdrl_add_library(xgdrl_monitoring
  SOURCES explain_wire.cc report_sender.cc resource_reporter.cc
          actor_state_publisher.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport)
