"""An example controller for the hexacopter suite, written against its documented topics only."""
