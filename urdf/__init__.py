"""The bundled models (youbot.urdf, slab.urdf), installed as coopenv._urdf."""
