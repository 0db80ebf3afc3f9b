"""The web HMI: the aiohttp server, its HTTP API and live stream, the page's layout and its
static files.
"""
