"""ROS 2 nodes of the controllers (rotor-side, grid-side, pitch): each wraps its component from
:mod:`dfig_control` through :class:`dfig_msgs_py.lockstep.LockstepNode` and runs as
``python -m dfig_control.nodes.<role>``."""
