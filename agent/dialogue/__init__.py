"""The teaching dialogue: the state machine, its replies, sessions and scripted conversations.
Talks to the world, the language front end and the recorder only through agent.core.ports."""
