"""Rows of the engine's workspace ``W``, shared by the engine (kernel.py) and
the per-model stages generated into each model's module (specialised.py).

``W`` has shape (W_ROWS + 2 * nmax, max(ntot, maxev + 1, 19)); everything the
executor needs lives here or in the record buffers its caller passes, so that
a return-map iteration allocates nothing.
"""
R_Y = 0
R_YNEW = 1
R_F = 2
R_FNEW = 3
R_XS = 4
R_TMP = 5
R_TMP2 = 6
R_XE = 7
R_XOLD = 8
R_AUX = 9
R_AUX2 = 10
R_K = 11          # 16 stage rows
R_D = 27          # 7 dense-output rows
R_GA = 34         # thresholds at the start of a sub-interval
R_GB = 35         # thresholds at its end
R_CT = 36         # candidate event times
R_CK = 37         # candidate event indices (as floats)
R_E = 38          # sensitivity of the mode-entry time (variational)
R_M = 39          # Phi + f- dt at an event (variational, n x n0)
R_S = 40          # the executor's resumable loop state (19 numbers)
W_ROWS = 41       # then nmax rows of the flow Jacobian and nmax rows of DT
