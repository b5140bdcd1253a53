"""The Euler-versus-quaternion study of the seed paper, live-run recording, and test tools."""
