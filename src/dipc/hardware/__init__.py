"""A real rig's files and what is learned from them: run logs, DFKI's model files, parameter
identification and the replay of a log."""
