"""Foxglove WebSocket protocol v1: pure protocol functions, schemas, and the asyncio server."""
