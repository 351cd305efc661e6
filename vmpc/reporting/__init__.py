"""Reporting: the HTML episode report, the drawing helpers it uses, and the scene inspector."""
