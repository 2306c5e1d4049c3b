#!/usr/bin/env python3
"""Placeholder until the graph exists: replaced by the full demo (issue 6)."""
print("hopper: nothing to run yet")
