"""The session recorder, an adapter: agent's Recorder port written to rerun .rrd files.

Import `recorder.recording` only where a recording is made: it imports rerun (about 0.3 s).
"""
