"""Presentation: the precision policy, plotting, results files, verify and the book pages."""
