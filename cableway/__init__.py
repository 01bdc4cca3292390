"""The cable-way cabin of the second source: a trolley on an inclined track
rope, a bearing sprung along the rope normal, a cabin swinging on a damped
hinge, towed from a winding drum.

Everything of this system is here: its parameters and study plans (params),
its result (result), its two formulations (ode: hand-derived equations of
motion with scipy; mbs: an Exudyn rigid-body model; they share only params
and result), their rows of the family table (family), its report section
(section) and its command (command).
"""
