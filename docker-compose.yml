# Skydrop with PostgreSQL and Redis: `docker compose up`, then http://127.0.0.1:8000/
# (create the first admin with: docker compose exec gcs sh -c 'echo "a long password" | skydrop-gcs create-user admin --role admin').
# A simulated drone and its agent: register a vehicle (UI, or `docker compose exec gcs skydrop-gcs add-vehicle
# sim-1 --home-lat 36.3831 --home-lon 127.3663 --home-alt 72`), then
#   SKYDROP_AGENT_TOKEN=<its token> docker compose --profile sim up -d
# The same against PX4 SITL (published image, Gazebo headless, PX4's own world and home):
#   SKYDROP_AGENT_TOKEN=<token> docker compose --profile px4 up -d

name: skydrop

services:
  gcs:
    build:
      context: .
      dockerfile: docker/gcs.Dockerfile
    environment:
      SKYDROP_DATABASE_URL: postgresql://skydrop:skydrop@postgres:5432/skydrop
      SKYDROP_REDIS_URL: redis://redis:6379/0
      SKYDROP_LOG_JSON: "true"
    ports:
      - "127.0.0.1:8000:8000"
    depends_on:
      postgres:
        condition: service_healthy
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 5
    restart: unless-stopped

  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: skydrop
      POSTGRES_PASSWORD: skydrop
      POSTGRES_DB: skydrop
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U skydrop -d skydrop"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  redis:
    image: redis:7
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  # One vehicle = an autopilot and its mission computer sharing one loopback, as on the airframe:
  # the agent joins the autopilot's network namespace and MAVSDK listens where PX4 SITL sends (udp 14540).
  sim:
    profiles: ["sim"]
    build:
      context: .
      dockerfile: docker/gcs.Dockerfile
    command: ["skydrop-sim", "--instance", "0", "--api-remote-port", "14540", "--no-gcs-link", "--truth-port", "8770", "--camera-port", "8771", "--camera-fps", "15"]
    restart: unless-stopped

  agent:
    profiles: ["sim"]
    build:
      context: .
      dockerfile: docker/gcs.Dockerfile
    network_mode: "service:sim"
    depends_on:
      gcs:
        condition: service_healthy
    environment:
      SKYDROP_AGENT_TOKEN: ${SKYDROP_AGENT_TOKEN:-}
      SKYDROP_AGENT_LOG_JSON: "true"
    # The sim's camera on the shared loopback: the vision landing on its MJPEG stream.
    command: ["skydrop-agent", "--autopilot", "udpin://0.0.0.0:14540", "--gcs-url", "ws://gcs:8000/api/agent/link", "--state-dir", "/app/data/agent", "--camera", "http://127.0.0.1:8771/stream.mjpg"]
    volumes:
      - agent-data:/app/data
    restart: unless-stopped

  px4:
    profiles: ["px4"]
    image: jonasvautherin/px4-gazebo-headless:1.14.3
    # The argument is where PX4 sends its API link (udp 14540): the shared loopback.
    command: ["127.0.0.1"]
    restart: unless-stopped

  agent-px4:
    profiles: ["px4"]
    build:
      context: .
      dockerfile: docker/gcs.Dockerfile
    network_mode: "service:px4"
    depends_on:
      gcs:
        condition: service_healthy
    environment:
      SKYDROP_AGENT_TOKEN: ${SKYDROP_AGENT_TOKEN:-}
      SKYDROP_AGENT_LOG_JSON: "true"
    command: ["skydrop-agent", "--autopilot", "udpin://0.0.0.0:14540", "--gcs-url", "ws://gcs:8000/api/agent/link", "--state-dir", "/app/data/agent"]
    volumes:
      - agent-px4-data:/app/data
    restart: unless-stopped

volumes:
  postgres-data:
  agent-data:
  agent-px4-data:
