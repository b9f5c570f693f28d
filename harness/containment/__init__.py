"""Running code the harness does not trust: the bubblewrap sandbox (`bwrap`), the contained
child process and its protocol (`sandbox`, `child`, `relay`), its resource limits
(`limits`), and which plug-in modules the harness itself may import (`plugin_probe`)."""
