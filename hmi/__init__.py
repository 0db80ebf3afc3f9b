"""Web HMI: server and page reading snapshots of the process image."""
