"""Command-line verbs of the tooling: each module has ``register(subparsers)``; the project's
single ``arm`` command (arm_bringup) registers them beside its own."""
