# shell: later
