"""The participant's pages between tasks: the flow through them, the inputs that move it, their texts,
and the experimenter's copy in the terminal."""
