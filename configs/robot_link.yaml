# How rrg talks to a robot driver (docs/robot-protocol.md): seconds each reply may take, and
# how a connection dropped between WRTs is re-made. Read by `--backend robot` and `rrg driver check`.
timeouts:
  connect: 10      # opening the socket
  hello: 10        # the handshake
  reset: 120       # homing the arm (a simulator driver builds its world here)
  execute: 300     # one WRT: guarded moves and closing the fingers
  lift: 300        # grasping with the goal WRT, lifting and judging
reconnect:
  attempts: 3      # a connection dropped between WRTs is re-made this many times
  wait: 1.0        # seconds between attempts
