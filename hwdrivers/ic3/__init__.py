"""The InertiaCube3 through InterSense's isense library: ctypes binding and recorder."""
