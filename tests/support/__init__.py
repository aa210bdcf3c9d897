"""Test doubles shared by the test tree: each defined here once and imported where it is used.

Fixtures (``virtual_pad``, ``pygame_events``) live in ``tests/conftest.py`` so pytest discovers them.
"""
