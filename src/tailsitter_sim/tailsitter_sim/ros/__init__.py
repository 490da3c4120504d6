"""The ROS 2 plumbing every node shares: the topic table (``topics``, ROS-free, derived from the
signal table ``tailsitter_sim.signals``), typed
parameters from the pydantic schemas (``params``) and the graph I/O (``io``: CDR encoders and
decoders, the node base class, QoS, the ready event). Nothing in the plant core imports it."""
