# Server plus a simulated fleet. Provision the cars first (see docker/README.md), then put each
# car's token in docker/fleet/<car>/token and its agent.json beside it.
services:
  server:
    build: { context: .., dockerfile: docker/Dockerfile.server }
    command: ["--self-signed", "/var/lib/paxsense/tls", "--public-read"]
    ports: ["8443:8443"]
    volumes: ["server-data:/var/lib/paxsense"]
  car-101: &agent
    build: { context: .., dockerfile: docker/Dockerfile.agent }
    depends_on: [server]
    volumes: ["./fleet/car-101:/etc/paxsense:ro", "server-data:/var/lib/paxsense/server:ro"]
  car-102: { <<: *agent, volumes: ["./fleet/car-102:/etc/paxsense:ro", "server-data:/var/lib/paxsense/server:ro"] }
  car-103: { <<: *agent, volumes: ["./fleet/car-103:/etc/paxsense:ro", "server-data:/var/lib/paxsense/server:ro"] }
  car-104: { <<: *agent, volumes: ["./fleet/car-104:/etc/paxsense:ro", "server-data:/var/lib/paxsense/server:ro"] }
volumes:
  server-data: {}
