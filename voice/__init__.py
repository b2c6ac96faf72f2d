"""Voice: the robot hears (speech recognition) and speaks (speech synthesis), offline.

An adapter like nlu/ and sim/: it imports only agent.core, and it is the one home of
pocketsphinx and faster_whisper. `open_transcriber(name)` and `EspeakSpeaker` are what the
composition root (app/commands, app/compose.py) builds; both satisfy the ports
`agent.core.ports.Transcriber` and `Speaker`.
"""

from voice.audio import SAMPLE_RATE, read_wav, write_wav
from voice.engines import ENGINES, open_transcriber

__all__ = ["ENGINES", "SAMPLE_RATE", "open_transcriber", "read_wav", "write_wav"]
