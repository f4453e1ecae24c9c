"""Device drivers: the WB-3 over CAN (python-can + a DBC through cantools) and the InertiaCube3
through InterSense's isense library (ctypes).

The only place in imubench that talks to hardware; everything here also runs without it,
against python-can's virtual bus (``wb3``) or a stand-in library built from C (``ic3``).
"""
