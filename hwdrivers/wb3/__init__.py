"""The WB-3 over CAN: protocol (DBC + cantools), driver, recorder and emulator."""
