"""The paper's evaluation: learning scenarios, the report, its summary and figures."""
