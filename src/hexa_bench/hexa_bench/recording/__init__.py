"""Recording: the bench node, its bag writer and ledger, and the divergence of the runs it records."""
