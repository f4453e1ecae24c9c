"""The WB-3 over CAN: the driver, the recorder and the emulator (the protocol and its DBC are a file format: imubench.io.wb3_protocol)."""
