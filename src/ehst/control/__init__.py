"""Pure-numpy control blocks: reference signals, three-state control, the sliding-mode
family (SMC, ASMC, ISMC, AISMC) and the pressure stabilizer.

No FMI imports here. Modules import each other relatively, because the FMU build vendors the
package under another name. Controller outputs ``u_dof`` (6,) are valve currents in A per DOF
through the paper's decomposition matrix J (Eq. 7): ``u_act = PAPER_DECOMPOSITION @ u_dof``.
"""
