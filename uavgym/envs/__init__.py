"""Gymnasium envs, one module per plant."""
