"""Predictor-based CACC: the bus contract, configuration, controller math and offline tools."""

__version__ = "0.1.0"
