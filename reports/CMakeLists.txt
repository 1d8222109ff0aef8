# Report generators (read only the results database) are added here.
