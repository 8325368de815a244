"""Formatting of each chapter's tables, figures and result-dependent clauses: one module per chapter."""
