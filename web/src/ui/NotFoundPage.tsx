import { Link, useLocation } from 'react-router-dom';

export function NotFoundPage() {
  const { pathname } = useLocation();
  return (
    <section>
      <h1>Nothing here</h1>
      <p>
        There is no page at <code>{pathname}</code>. <Link to="/">Go to the start page.</Link>
      </p>
    </section>
  );
}
