"""Pure maths of the method: potentials, RSS, PF-OAPP weights, occlusion, perception labels,
frames, vehicle dynamics and control. numpy only: no SUMO, no plotting, no file I/O
(``tests/test_layers.py`` enforces it)."""
