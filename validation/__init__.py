"""Comparison, metrics and the report: runs both formulations, holds them
against each other and against exact solutions (validation.exact), and
writes the report. The Python API is validation.api.
"""
