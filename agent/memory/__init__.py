"""The robot's memory: working memory of the session and long-term memory in SQLite."""
